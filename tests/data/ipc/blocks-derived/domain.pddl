;; Blocksworld with derived predicates: clear, handempty and the transitive `above` are
;; axioms (:derived), recursively for `above`; the goal mentions a derived atom.
(define (domain blocks-derived)
  (:requirements :strips :typing :derived-predicates :negative-preconditions
                 :existential-preconditions :disjunctive-preconditions :equality)
  (:types block)
  (:predicates (on ?x - block ?y - block)
               (ontable ?x - block)
               (holding ?x - block)
               (clear ?x - block)
               (handempty)
               (above ?x - block ?y - block))

  (:derived (clear ?x - block)
            (and (not (holding ?x)) (not (exists (?y - block) (on ?y ?x)))))
  (:derived (handempty)
            (not (exists (?x - block) (holding ?x))))
  (:derived (above ?x - block ?y - block)
            (or (on ?x ?y) (exists (?z - block) (and (on ?x ?z) (above ?z ?y)))))

  (:action pick-up
    :parameters (?x - block)
    :precondition (and (clear ?x) (ontable ?x) (handempty))
    :effect (and (not (ontable ?x)) (holding ?x)))

  (:action put-down
    :parameters (?x - block)
    :precondition (holding ?x)
    :effect (and (not (holding ?x)) (ontable ?x)))

  (:action stack
    :parameters (?x - block ?y - block)
    :precondition (and (holding ?x) (clear ?y) (not (= ?x ?y)))
    :effect (and (not (holding ?x)) (on ?x ?y)))

  (:action unstack
    :parameters (?x - block ?y - block)
    :precondition (and (on ?x ?y) (clear ?x) (handempty))
    :effect (and (holding ?x) (not (on ?x ?y)))))
