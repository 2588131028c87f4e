; negated compound preconditions (not and / not or / not exists / not forall / not imply), and
; an atom both deleted and conditionally added by one action (the add wins)
(define (domain negation)
  (:requirements :adl)
  (:types item)
  (:predicates (p ?x - item) (q ?x - item) (r ?x ?y - item) (flag))
  (:action set-p
    :parameters (?x ?y - item)
    :precondition (and (not (= ?x ?y)) (not (and (p ?x) (p ?y))))
    :effect (p ?x))
  (:action set-q
    :parameters (?x - item)
    :precondition (not (or (q ?x) (exists (?z - item) (r ?z ?x))))
    :effect (q ?x))
  (:action relate
    :parameters (?x ?y - item)
    :precondition (not (imply (p ?x) (q ?y)))
    :effect (r ?x ?y))
  (:action clear-all
    :parameters ()
    :precondition (not (forall (?z - item) (not (p ?z))))
    :effect (forall (?z - item) (and (not (p ?z)) (not (q ?z)) (when (flag) (q ?z)))))
  (:action toggle
    :parameters ()
    :precondition ()
    :effect (and (when (flag) (not (flag))) (when (not (flag)) (flag))))
  (:action unrelate
    :parameters (?x ?y - item)
    :precondition (r ?x ?y)
    :effect (not (r ?x ?y))))
