; Transport city-sequential-3nodes-1000size-2degree-100mindistance-1trucks-2packages
(define (problem transport-city-sequential-3nodes-1trucks-2packages)
  (:domain transport)
  (:objects city-loc-1 city-loc-2 city-loc-3 - location
            truck-1 - vehicle
            package-1 package-2 - package
            capacity-0 capacity-1 capacity-2 - capacity-number)
  (:init (capacity-predecessor capacity-0 capacity-1)
         (capacity-predecessor capacity-1 capacity-2)
         (road city-loc-1 city-loc-2) (road city-loc-2 city-loc-1)
         (road city-loc-2 city-loc-3) (road city-loc-3 city-loc-2)
         (at package-1 city-loc-1)
         (at package-2 city-loc-3)
         (at truck-1 city-loc-2)
         (capacity truck-1 capacity-2))
  (:goal (and (at package-1 city-loc-3) (at package-2 city-loc-1))))
