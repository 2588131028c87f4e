(define (domain containers)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types box)
  (:predicates
    (in ?x - box ?y - box)
    (loose ?x - box)
    (empty ?x - box))

  (:action nest
    :parameters (?x - box ?y - box)
    :precondition (and (loose ?x)
                       (loose ?y)
                       (empty ?y)
                       (not (= ?x ?y)))
    :effect (and (in ?x ?y)
                 (not (loose ?x))
                 (not (empty ?y))))

  (:action unnest
    :parameters (?x - box ?y - box)
    :precondition (and (in ?x ?y) (loose ?y))
    :effect (and (not (in ?x ?y))
                 (loose ?x)
                 (empty ?y))))
