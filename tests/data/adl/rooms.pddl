; exists and or in preconditions: a light goes on when someone is in the room or its alarm rings
(define (domain rooms)
  (:requirements :adl)
  (:types person room)
  (:predicates (in ?p - person ?r - room) (lit ?r - room) (alarm ?r - room) (door ?r1 ?r2 - room))
  (:action switch-on
    :parameters (?r - room)
    :precondition (and (not (lit ?r)) (or (exists (?p - person) (in ?p ?r)) (alarm ?r)))
    :effect (lit ?r))
  (:action switch-off
    :parameters (?r - room)
    :precondition (and (lit ?r) (not (exists (?p - person) (in ?p ?r))))
    :effect (not (lit ?r)))
  (:action walk
    :parameters (?p - person ?from ?to - room)
    :precondition (and (in ?p ?from) (door ?from ?to) (or (lit ?to) (lit ?from)))
    :effect (and (in ?p ?to) (not (in ?p ?from))))
  (:action ring
    :parameters (?r - room)
    :precondition (and (not (alarm ?r)) (exists (?p - person) (and (in ?p ?r) (not (lit ?r)))))
    :effect (alarm ?r))
  (:action reset
    :parameters (?r - room)
    :precondition (alarm ?r)
    :effect (not (alarm ?r))))
