(define (problem realrobot-3x3)
  (:domain realrobot)
  (:objects
    red-cube blue-cube yellow-cube - item
    red blue yellow - color)
  (:init
    (in-table-section red-cube red)
    (in-table-section blue-cube blue)
    (in-table-section yellow-cube yellow)
    (robot-gripper-empty))
  (:goal
    (and
      (in-table-section red-cube blue)
      (in-table-section blue-cube yellow)
      (in-table-section yellow-cube red)
      (robot-gripper-empty))))
