(define (problem sokoban-1) (:domain sokoban-like)
  (:objects man s1 - thing l1 l2 l3 l4 l5 l6 - location left right up down - direction)
  (:init (player man) (at man l1) (move-dir l1 l2 right) (move-dir l2 l1 left) (move-dir l2 l3 right) (move-dir l3 l2 left) (move-dir l3 l4 right) (move-dir l4 l3 left) (move-dir l4 l5 right) (move-dir l5 l4 left) (move-dir l3 l6 down) (move-dir l6 l3 up) (at s1 l3) (is-nongoal l1) (is-nongoal l2) (clear l2) (is-nongoal l3) (is-nongoal l4) (clear l4) (is-goal l5) (clear l5) (is-nongoal l6) (clear l6))
  (:goal (and (at-goal s1))))
