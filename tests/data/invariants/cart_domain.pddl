; Conditional and quantified effects: `dump` empties the cart where it stands (each package's
; add is balanced by the delete in the same effect), `teleport` moves the cart by deleting
; every cart position that holds (a quantified delete whose binding must be found).
(define (domain cart)
  (:requirements :typing :adl)
  (:types loc pkg)
  (:predicates (cart-at ?l - loc) (at ?p - pkg ?l - loc) (in ?p - pkg))
  (:action load :parameters (?p - pkg ?l - loc)
    :precondition (and (at ?p ?l) (cart-at ?l))
    :effect (and (in ?p) (not (at ?p ?l))))
  (:action unload :parameters (?p - pkg ?l - loc)
    :precondition (and (in ?p) (cart-at ?l))
    :effect (and (at ?p ?l) (not (in ?p))))
  (:action dump :parameters (?l - loc)
    :precondition (cart-at ?l)
    :effect (forall (?p - pkg) (when (in ?p) (and (at ?p ?l) (not (in ?p))))))
  (:action teleport :parameters (?from ?to - loc)
    :precondition (and (cart-at ?from) (not (= ?from ?to)))
    :effect (and (cart-at ?to) (forall (?l - loc) (when (cart-at ?l) (not (cart-at ?l)))))))
