(define (domain tables)
  (:requirements :strips :typing)
  (:types item table)
  (:predicates
    (on-table ?i - item ?t - table)
    (robot-gripping ?i - item)
    (robot-gripper-empty))

  (:action pick-up
    :parameters (?i - item ?t - table)
    :precondition (and (on-table ?i ?t) (robot-gripper-empty))
    :effect (and (not (on-table ?i ?t))
                 (not (robot-gripper-empty))
                 (robot-gripping ?i)))

  (:action put-down
    :parameters (?i - item ?t - table)
    :precondition (robot-gripping ?i)
    :effect (and (on-table ?i ?t)
                 (robot-gripper-empty)
                 (not (robot-gripping ?i)))))
