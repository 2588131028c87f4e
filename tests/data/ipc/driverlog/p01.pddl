(define (problem DLOG-1-1-2)
  (:domain driverlog)
  (:objects driver1 - driver
            truck1 - truck
            package1 package2 - obj
            s0 s1 s2 p0-1 p1-2 - location)
  (:init (at driver1 s1)
         (at truck1 s0) (empty truck1)
         (at package1 s0) (at package2 s2)
         (path s1 p0-1) (path p0-1 s1) (path s0 p0-1) (path p0-1 s0)
         (path s1 p1-2) (path p1-2 s1) (path s2 p1-2) (path p1-2 s2)
         (link s0 s1) (link s1 s0) (link s1 s2) (link s2 s1))
  (:goal (and (at driver1 s1) (at truck1 s1) (at package1 s2) (at package2 s0))))
