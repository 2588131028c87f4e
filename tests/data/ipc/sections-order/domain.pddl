;; Domain sections out of BNF order (FD warns and accepts): :predicates first, then
;; :constants, then :types, then :requirements; comments and odd spacing in between.
(define (domain shuffle)
  (:predicates (at ?t - token ?c - cell)   ; predicates before their types
               (next ?a ?b - cell)
               (free ?c - cell)
               (marked ?c - cell))
  (:constants home - cell)
  (:types token cell)
  (:requirements :typing :strips)

  (:action step
    :parameters (?t - token ?a ?b - cell)
    :precondition (and (at ?t ?a) (next ?a ?b) (free ?b))
    :effect (and (not (at ?t ?a)) (free ?a) (at ?t ?b) (not (free ?b)) (marked ?b)))

  (:action
     reset
    :parameters   (?t - token ?a - cell)
    :precondition (and (at ?t ?a) (free home))
    :effect       (and (not (at ?t ?a)) (free ?a) (at ?t home) (not (free home)))))
