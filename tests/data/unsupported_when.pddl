(define (domain unsupported)
  (:requirements :strips :typing :conditional-effects)
  (:types thing)
  (:predicates (dirty ?x - thing) (clean ?x - thing))
  (:action push
    :parameters (?x - thing)
    :precondition (and (dirty ?x))
    :effect (and (when (dirty ?x) (clean ?x)))))
