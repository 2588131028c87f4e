;; Numeric-looking object names: counter values 0 1 2 3 and cells 00 01 10 11 (so "01" and
;; "1" are different objects), counters named 1st and 2nd.
(define (domain counters)
  (:requirements :strips :typing)
  (:types counter num cell)
  (:predicates (value ?c - counter ?n - num)
               (succ ?n ?m - num)
               (token-at ?c - cell)
               (adjacent ?a ?b - cell)
               (bumped ?c - counter ?x - cell))

  (:action inc
    :parameters (?c - counter ?n ?m - num)
    :precondition (and (value ?c ?n) (succ ?n ?m))
    :effect (and (not (value ?c ?n)) (value ?c ?m)))

  (:action dec
    :parameters (?c - counter ?n ?m - num)
    :precondition (and (value ?c ?m) (succ ?n ?m))
    :effect (and (not (value ?c ?m)) (value ?c ?n)))

  (:action slide
    :parameters (?a ?b - cell ?c - counter ?n ?m - num)
    :precondition (and (token-at ?a) (adjacent ?a ?b) (value ?c ?m) (succ ?n ?m))
    :effect (and (not (token-at ?a)) (token-at ?b) (bumped ?c ?b)
                 (not (value ?c ?m)) (value ?c ?n))))
