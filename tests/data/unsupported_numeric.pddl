(define (domain unsupported)
  (:requirements :strips :typing :numeric-fluents)
  (:types thing)
  (:predicates (dirty ?x - thing) (clean ?x - thing))
  (:functions (cost ?x - thing))
  (:action wash
    :parameters (?x - thing)
    :precondition (and (dirty ?x))
    :effect (and (clean ?x) (increase (cost ?x) 1))))
