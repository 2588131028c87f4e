(define (problem realrobot-4x4)
  (:domain realrobot)
  (:objects
    red-cube blue-cube yellow-cube green-cube - item
    red blue yellow green - color)
  (:init
    (in-table-section red-cube red)
    (in-table-section blue-cube blue)
    (in-table-section yellow-cube yellow)
    (in-table-section green-cube green)
    (robot-gripper-empty))
  (:goal
    (and
      (in-table-section red-cube blue)
      (in-table-section blue-cube yellow)
      (in-table-section yellow-cube green)
      (in-table-section green-cube red)
      (robot-gripper-empty))))
