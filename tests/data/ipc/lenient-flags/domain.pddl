;; Missing requirement flags: declares only :strips, yet uses typing, negative and existential
;; preconditions and equality (planners such as FD accept this; the BNF does not).
(define (domain courier)
  (:requirements :strips)
  (:types location parcel van)
  (:predicates (at-van ?v - van ?l - location)
               (at ?p - parcel ?l - location)
               (loaded ?p - parcel ?v - van)
               (road ?a ?b - location)
               (delivered ?p - parcel))

  (:action drive
    :parameters (?v - van ?from ?to - location)
    :precondition (and (at-van ?v ?from) (road ?from ?to) (not (= ?from ?to)))
    :effect (and (not (at-van ?v ?from)) (at-van ?v ?to)))

  (:action load
    :parameters (?p - parcel ?v - van ?l - location)
    :precondition (and (at ?p ?l) (at-van ?v ?l) (not (delivered ?p)))
    :effect (and (not (at ?p ?l)) (loaded ?p ?v)))

  (:action unload
    :parameters (?p - parcel ?v - van ?l - location)
    :precondition (and (loaded ?p ?v) (at-van ?v ?l))
    :effect (and (not (loaded ?p ?v)) (at ?p ?l)))

  (:action sign
    :parameters (?p - parcel ?l - location)
    :precondition (and (at ?p ?l) (not (exists (?v - van) (at-van ?v ?l))))
    :effect (delivered ?p)))
