(define (domain unsupported)
  (:requirements :strips :typing :disjunctive-preconditions)
  (:types thing)
  (:predicates (dirty ?x - thing) (clean ?x - thing))
  (:action go
    :parameters (?x - thing)
    :precondition (or (dirty ?x) (clean ?x))
    :effect (and (clean ?x))))
