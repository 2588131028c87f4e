(define (problem tables-6x5)
  (:domain tables)
  (:objects
    milk-carton green-bottle red-apple cereal-box coffee-mug banana - item
    wood-table white-table black-table glass-table metal-table - table)
  (:init
    (on-table milk-carton wood-table)
    (on-table green-bottle white-table)
    (on-table red-apple black-table)
    (on-table cereal-box glass-table)
    (on-table coffee-mug metal-table)
    (on-table banana wood-table)
    (robot-gripper-empty))
  (:goal
    (and
      (on-table milk-carton white-table)
      (on-table green-bottle black-table)
      (on-table red-apple glass-table)
      (on-table cereal-box metal-table)
      (on-table coffee-mug wood-table)
      (on-table banana white-table)
      (robot-gripper-empty))))
