(define (problem depotprob1)
  (:domain Depot)
  (:objects depot0 - depot
            distributor0 - distributor
            truck0 - truck
            pallet0 pallet1 - pallet
            crate0 crate1 - crate
            hoist0 hoist1 - hoist)
  (:init (at pallet0 depot0) (clear crate1)
         (at pallet1 distributor0) (clear pallet1)
         (at truck0 distributor0)
         (at hoist0 depot0) (available hoist0)
         (at hoist1 distributor0) (available hoist1)
         (at crate0 depot0) (on crate0 pallet0)
         (at crate1 depot0) (on crate1 crate0))
  (:goal (and (on crate0 pallet1) (on crate1 crate0))))
