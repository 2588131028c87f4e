(define (problem DLOG-2-2-2)
  (:domain driverlog)
  (:objects driver1 driver2 - driver
            truck1 truck2 - truck
            package1 package2 - obj
            s0 s1 p0-1 - location)
  (:init (at driver1 s0) (at driver2 s1)
         (at truck1 s0) (empty truck1)
         (at truck2 s1) (empty truck2)
         (at package1 s0) (at package2 s1)
         (path s0 p0-1) (path p0-1 s0) (path s1 p0-1) (path p0-1 s1)
         (link s0 s1) (link s1 s0))
  (:goal (and (at package1 s1) (at package2 s0) (at driver1 s1))))
