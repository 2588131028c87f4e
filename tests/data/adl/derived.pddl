; blocks with derived predicates: `clear` (negation of an existential), `above` (transitive
; closure of `on`), `free` (a higher stratum: the negation of `above`), used in preconditions,
; in effect conditions and in the goal
(define (domain derived-blocks)
  (:requirements :adl :derived-predicates)
  (:types block)
  (:predicates (on ?x ?y - block) (ontable ?x - block) (holding ?x - block) (handempty)
               (marked ?x - block)
               (clear ?x - block) (above ?x ?y - block) (free ?x - block))
  (:derived (clear ?x - block)
    (and (not (holding ?x)) (not (exists (?y - block) (on ?y ?x)))))
  (:derived (above ?x ?y - block)
    (or (on ?x ?y) (exists (?z - block) (and (on ?x ?z) (above ?z ?y)))))
  (:derived (free ?x - block)
    (not (exists (?y - block) (above ?y ?x))))
  (:action pick-up
    :parameters (?x - block)
    :precondition (and (clear ?x) (ontable ?x) (handempty))
    :effect (and (not (ontable ?x)) (not (handempty)) (holding ?x)))
  (:action put-down
    :parameters (?x - block)
    :precondition (holding ?x)
    :effect (and (ontable ?x) (handempty) (not (holding ?x))))
  (:action stack
    :parameters (?x ?y - block)
    :precondition (and (holding ?x) (clear ?y))
    :effect (and (on ?x ?y) (handempty) (not (holding ?x))))
  (:action unstack
    :parameters (?x ?y - block)
    :precondition (and (on ?x ?y) (clear ?x) (handempty))
    :effect (and (holding ?x) (not (on ?x ?y)) (not (handempty))))
  (:action mark
    :parameters (?x ?y - block)
    :precondition (and (above ?x ?y) (not (marked ?y)))
    :effect (marked ?y))
  (:action unmark
    :parameters (?y - block)
    :precondition (and (marked ?y) (free ?y))
    :effect (not (marked ?y)))
  (:action tidy-up
    :parameters ()
    :precondition (handempty)
    :effect (forall (?x - block) (when (not (clear ?x)) (not (marked ?x))))))
