; ADL constructs without their :requirements flags (Fast Downward and unified-planning accept it)
(define (domain rooms)
  (:requirements :strips :typing)
  (:types room switch - object)
  (:predicates (lit ?r - room) (wired ?s - switch ?r - room) (on ?s - switch) (broken ?s - switch))
  (:action switch-on
    :parameters (?s - switch)
    :precondition (and (not (on ?s)) (not (broken ?s)))
    :effect (and (on ?s) (forall (?r - room) (when (wired ?s ?r) (lit ?r)))))
  (:action switch-off
    :parameters (?s - switch)
    :precondition (or (on ?s) (exists (?r - room) (and (wired ?s ?r) (lit ?r))))
    :effect (and (not (on ?s)) (forall (?r - room) (when (wired ?s ?r) (not (lit ?r))))))
  (:action wear-out
    :parameters (?s - switch)
    :precondition (forall (?r - room) (imply (wired ?s ?r) (lit ?r)))
    :effect (broken ?s)))
