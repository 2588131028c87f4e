; derived.pddl with its derived predicates expanded by hand for 3 blocks (unified-planning reads no :derived)
; blocks with derived predicates: `clear` (negation of an existential), `above` (transitive
; closure of `on`), `free` (a higher stratum: the negation of `above`), used in preconditions,
; in effect conditions and in the goal
(define (domain derived-blocks)
  (:requirements :adl)
  (:types block)
  (:predicates (on ?x ?y - block) (ontable ?x - block) (holding ?x - block) (handempty)
               (marked ?x - block))
  (:action pick-up
    :parameters (?x - block)
    :precondition (and (and (not (holding ?x)) (not (exists (?c - block) (on ?c ?x)))) (ontable ?x) (handempty))
    :effect (and (not (ontable ?x)) (not (handempty)) (holding ?x)))
  (:action put-down
    :parameters (?x - block)
    :precondition (holding ?x)
    :effect (and (ontable ?x) (handempty) (not (holding ?x))))
  (:action stack
    :parameters (?x ?y - block)
    :precondition (and (holding ?x) (and (not (holding ?y)) (not (exists (?c - block) (on ?c ?y)))))
    :effect (and (on ?x ?y) (handempty) (not (holding ?x))))
  (:action unstack
    :parameters (?x ?y - block)
    :precondition (and (on ?x ?y) (and (not (holding ?x)) (not (exists (?c - block) (on ?c ?x)))) (handempty))
    :effect (and (holding ?x) (not (on ?x ?y)) (not (handempty))))
  (:action mark
    :parameters (?x ?y - block)
    :precondition (and (or (on ?x ?y) (exists (?z1 - block) (and (on ?x ?z1) (on ?z1 ?y))) (exists (?z1 ?w1 - block) (and (on ?x ?z1) (on ?z1 ?w1) (on ?w1 ?y)))) (not (marked ?y)))
    :effect (marked ?y))
  (:action unmark
    :parameters (?y - block)
    :precondition (and (marked ?y) (not (exists (?f - block) (or (on ?f ?y) (exists (?z9 - block) (and (on ?f ?z9) (on ?z9 ?y))) (exists (?z9 ?w9 - block) (and (on ?f ?z9) (on ?z9 ?w9) (on ?w9 ?y)))))))
    :effect (not (marked ?y)))
  (:action tidy-up
    :parameters ()
    :precondition (handempty)
    :effect (forall (?x - block) (when (not (and (not (holding ?x)) (not (exists (?c - block) (on ?c ?x))))) (not (marked ?x))))))
