(define (domain realrobot)
  (:requirements :strips :typing)
  (:types item color)
  (:predicates
    (in-table-section ?i - item ?c - color)
    (robot-holding-in-air ?i - item)
    (robot-gripper-empty))

  (:action pick-up
    :parameters (?i - item ?c - color)
    :precondition (and (in-table-section ?i ?c) (robot-gripper-empty))
    :effect (and (not (in-table-section ?i ?c))
                 (not (robot-gripper-empty))
                 (robot-holding-in-air ?i)))

  (:action put-down
    :parameters (?i - item ?c - color)
    :precondition (robot-holding-in-air ?i)
    :effect (and (in-table-section ?i ?c)
                 (robot-gripper-empty)
                 (not (robot-holding-in-air ?i)))))
