;; Lights: robots switch lights in rooms. Existential preconditions (a robot in the room, or
;; in a neighbouring room for the remote switch), a negated existential, disjunction.
(define (domain lights)
  (:requirements :strips :typing :negative-preconditions :existential-preconditions
                 :disjunctive-preconditions)
  (:types room robot)
  (:predicates (at ?r - robot ?x - room)
               (adj ?x ?y - room)
               (lit ?x - room)
               (locked ?x - room)
               (has-key ?r - robot))

  (:action move
    :parameters (?r - robot ?x ?y - room)
    :precondition (and (at ?r ?x) (adj ?x ?y) (or (not (locked ?y)) (has-key ?r)))
    :effect (and (not (at ?r ?x)) (at ?r ?y)))

  (:action switch-on
    :parameters (?x - room)
    :precondition (and (not (lit ?x)) (exists (?r - robot) (at ?r ?x)))
    :effect (lit ?x))

  (:action remote-switch-on
    :parameters (?x - room)
    :precondition (and (not (lit ?x))
                       (exists (?r - robot ?y - room) (and (at ?r ?y) (adj ?y ?x) (has-key ?r))))
    :effect (lit ?x))

  (:action switch-off
    :parameters (?x - room)
    :precondition (and (lit ?x) (not (exists (?r - robot) (at ?r ?x))))
    :effect (not (lit ?x))))
