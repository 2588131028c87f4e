(define (problem depotprob2)
  (:domain Depot)
  (:objects depot0 - depot
            distributor0 - distributor
            truck0 - truck
            pallet0 pallet1 pallet2 - pallet
            crate0 crate1 - crate
            hoist0 hoist1 - hoist)
  (:init (at pallet0 depot0) (clear crate1)
         (at pallet1 distributor0) (clear crate0)
         (at pallet2 depot0) (clear pallet2)
         (at truck0 depot0)
         (at hoist0 depot0) (available hoist0)
         (at hoist1 distributor0) (available hoist1)
         (at crate0 distributor0) (on crate0 pallet1)
         (at crate1 depot0) (on crate1 pallet0))
  (:goal (and (on crate0 pallet2) (on crate1 crate0))))
