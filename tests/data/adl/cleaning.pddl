; imply: a room is done when every object in it is clean; fragile objects need gloves
(define (domain cleaning)
  (:requirements :adl)
  (:types obj room)
  (:predicates (in-room ?o - obj ?r - room) (fragile ?o - obj) (clean ?o - obj) (gloves) (done ?r - room))
  (:action wash
    :parameters (?o - obj)
    :precondition (and (not (clean ?o)) (imply (fragile ?o) (gloves)))
    :effect (clean ?o))
  (:action soil
    :parameters (?o - obj ?r - room)
    :precondition (and (clean ?o) (in-room ?o ?r))
    :effect (and (not (clean ?o)) (not (done ?r))))
  (:action gloves-on :parameters () :precondition (not (gloves)) :effect (gloves))
  (:action gloves-off :parameters () :precondition (gloves) :effect (not (gloves)))
  (:action finish
    :parameters (?r - room)
    :precondition (and (not (done ?r)) (forall (?o - obj) (imply (in-room ?o ?r) (clean ?o))))
    :effect (done ?r)))
