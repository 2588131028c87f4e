(define (problem ferry-2) (:domain ferry)
  (:objects l0 l1 l2 c0 c1 c2)
  (:init (location l0) (location l1) (location l2) (car c0) (car c1) (car c2) (not-eq l0 l1) (not-eq l0 l2) (not-eq l1 l0) (not-eq l1 l2) (not-eq l2 l0) (not-eq l2 l1) (at c0 l0) (at c1 l1) (at c2 l2) (at-ferry l0) (empty-ferry))
  (:goal (and (at c0 l1) (at c1 l2) (at c2 l0))))
