; marking.pddl with its nested forall flattened (unified-planning reads no nested forall effects)
; nested forall-when effects, a disjunctive and an existential `when` condition, static edges
(define (domain marking)
  (:requirements :adl)
  (:types node)
  (:predicates (edge ?x ?y - node) (marked ?x - node) (blocked ?x - node) (source ?x - node))
  (:action spread
    :parameters ()
    :precondition ()
    :effect (forall (?x ?y - node)
              (when (and (edge ?x ?y) (marked ?x) (not (blocked ?y))) (marked ?y))))
  (:action block
    :parameters (?x - node)
    :precondition (not (blocked ?x))
    :effect (and (blocked ?x)
                 (forall (?y - node) (when (or (edge ?x ?y) (edge ?y ?x)) (not (marked ?y))))))
  (:action unblock
    :parameters (?x - node)
    :precondition (blocked ?x)
    :effect (and (not (blocked ?x))
                 (when (exists (?y - node) (and (edge ?y ?x) (marked ?y))) (marked ?x))))
  (:action seed
    :parameters (?x - node)
    :precondition (and (source ?x) (not (marked ?x)))
    :effect (marked ?x)))
