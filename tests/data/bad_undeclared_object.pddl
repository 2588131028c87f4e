(define (problem tables-3x3)
  (:domain tables)
  (:objects
    milk-carton green-bottle red-apple - item
    wood-table white-table black-table - table)
  (:init
    (on-table milk-carton wood-table)
    (on-table green-bottle white-table)
    (on-table zz black-table)
    (robot-gripper-empty))
  (:goal
    (and
      (on-table milk-carton white-table)
      (on-table green-bottle black-table)
      (on-table red-apple wood-table)
      (robot-gripper-empty))))
