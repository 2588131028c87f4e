(define (problem tables-4x3)
  (:domain tables)
  (:objects
    milk-carton green-bottle red-apple cereal-box - item
    wood-table white-table black-table - table)
  (:init
    (on-table milk-carton wood-table)
    (on-table green-bottle white-table)
    (on-table red-apple black-table)
    (on-table cereal-box wood-table)
    (robot-gripper-empty))
  (:goal
    (and
      (on-table milk-carton white-table)
      (on-table green-bottle black-table)
      (on-table red-apple wood-table)
      (on-table cereal-box white-table)
      (robot-gripper-empty))))
