(define (domain logistics-lite)
  (:requirements :strips :typing)
  (:types vehicle package location - object truck car - vehicle)
  (:constants depot - location)
  (:predicates (at ?v - vehicle ?l - location) (loaded ?p - package ?t - truck) (road ?a - location ?b - location))
  (:action drive
    :parameters (?v - vehicle ?from - location ?to - location)
    :precondition (and (at ?v ?from) (road ?from ?to))
    :effect (and (not (at ?v ?from)) (at ?v ?to)))
  (:action load
    :parameters (?p - package ?t - truck ?l - location)
    :precondition (and (at ?t ?l))
    :effect (and (loaded ?p ?t))))
