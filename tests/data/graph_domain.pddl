(define (domain graph)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types node)
  (:predicates (edge ?x - node ?y - node) (free ?x - node))
  (:action link
    :parameters (?x - node ?y - node)
    :precondition (and (free ?x) (not (= ?x ?y)))
    :effect (and (edge ?x ?y) (not (free ?x))))
  (:action unlink
    :parameters (?x - node ?y - node)
    :precondition (and (edge ?x ?y))
    :effect (and (not (edge ?x ?y)) (free ?x))))
