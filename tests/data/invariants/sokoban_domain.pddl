; A sokoban-like domain: the player and the stones are both of type `thing`, and `push`
; has no inequality between them (only the static `player` predicate tells them apart).
(define (domain sokoban-like)
  (:requirements :strips :typing)
  (:types thing location direction)
  (:predicates
    (player ?p - thing)
    (move-dir ?from ?to - location ?dir - direction)
    (is-goal ?l - location)
    (is-nongoal ?l - location)
    (at ?t - thing ?l - location)
    (clear ?l - location)
    (at-goal ?s - thing))

  (:action move
    :parameters (?p - thing ?from ?to - location ?dir - direction)
    :precondition (and (player ?p) (at ?p ?from) (clear ?to) (move-dir ?from ?to ?dir))
    :effect (and (not (at ?p ?from)) (not (clear ?to)) (at ?p ?to) (clear ?from)))

  (:action push-to-nongoal
    :parameters (?p ?s - thing ?ppos ?from ?to - location ?dir - direction)
    :precondition (and (player ?p) (at ?p ?ppos) (at ?s ?from) (clear ?to)
                       (move-dir ?ppos ?from ?dir) (move-dir ?from ?to ?dir) (is-nongoal ?to))
    :effect (and (not (at ?p ?ppos)) (not (at ?s ?from)) (not (clear ?to))
                 (at ?p ?from) (at ?s ?to) (clear ?ppos) (not (at-goal ?s))))

  (:action push-to-goal
    :parameters (?p ?s - thing ?ppos ?from ?to - location ?dir - direction)
    :precondition (and (player ?p) (at ?p ?ppos) (at ?s ?from) (clear ?to)
                       (move-dir ?ppos ?from ?dir) (move-dir ?from ?to ?dir) (is-goal ?to))
    :effect (and (not (at ?p ?ppos)) (not (at ?s ?from)) (not (clear ?to))
                 (at ?p ?from) (at ?s ?to) (clear ?ppos) (at-goal ?s))))
