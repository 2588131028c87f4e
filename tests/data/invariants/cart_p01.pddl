(define (problem cart-1) (:domain cart)
  (:objects l1 l2 l3 - loc a b c - pkg)
  (:init (cart-at l1) (at a l1) (at b l2) (in c))
  (:goal (and (at c l3))))
