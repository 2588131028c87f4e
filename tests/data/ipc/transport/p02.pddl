(define (problem transport-city-sequential-4nodes-2trucks-2packages)
  (:domain transport)
  (:objects city-loc-1 city-loc-2 city-loc-3 city-loc-4 - location
            truck-1 truck-2 - vehicle
            package-1 package-2 - package
            capacity-0 capacity-1 - capacity-number)
  (:init (capacity-predecessor capacity-0 capacity-1)
         (road city-loc-1 city-loc-2) (road city-loc-2 city-loc-1)
         (road city-loc-2 city-loc-3) (road city-loc-3 city-loc-2)
         (road city-loc-3 city-loc-4) (road city-loc-4 city-loc-3)
         (road city-loc-4 city-loc-1) (road city-loc-1 city-loc-4)
         (at package-1 city-loc-1)
         (at package-2 city-loc-2)
         (at truck-1 city-loc-3)
         (capacity truck-1 capacity-1)
         (at truck-2 city-loc-1)
         (capacity truck-2 capacity-1))
  (:goal (and (at package-1 city-loc-3) (at package-2 city-loc-4))))
