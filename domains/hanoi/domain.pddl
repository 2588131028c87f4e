(define (domain hanoi)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types disc peg - place
          place - object)
  (:predicates
    (on ?d - disc ?p - place)
    (clear ?p - place)
    (smaller ?p - place ?d - disc))

  (:action move
    :parameters (?d - disc ?from - place ?to - place)
    :precondition (and (smaller ?to ?d)
                       (on ?d ?from)
                       (clear ?d)
                       (clear ?to)
                       (not (= ?from ?to)))
    :effect (and (clear ?from)
                 (on ?d ?to)
                 (not (on ?d ?from))
                 (not (clear ?to)))))
