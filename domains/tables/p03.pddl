(define (problem tables-5x4)
  (:domain tables)
  (:objects
    milk-carton green-bottle red-apple cereal-box coffee-mug - item
    wood-table white-table black-table glass-table - table)
  (:init
    (on-table milk-carton wood-table)
    (on-table green-bottle white-table)
    (on-table red-apple black-table)
    (on-table cereal-box glass-table)
    (on-table coffee-mug wood-table)
    (robot-gripper-empty))
  (:goal
    (and
      (on-table milk-carton white-table)
      (on-table green-bottle black-table)
      (on-table red-apple glass-table)
      (on-table cereal-box wood-table)
      (on-table coffee-mug white-table)
      (robot-gripper-empty))))
