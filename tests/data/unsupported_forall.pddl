(define (domain unsupported)
  (:requirements :strips :typing :universal-preconditions)
  (:types thing)
  (:predicates (dirty ?x - thing) (clean ?x - thing))
  (:action clean
    :parameters (?x - thing)
    :precondition (forall (?y - thing) (dirty ?y))
    :effect (and (clean ?x))))
