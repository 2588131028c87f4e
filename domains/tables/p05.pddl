(define (problem tables-8x6)
  (:domain tables)
  (:objects
    milk-carton green-bottle red-apple cereal-box coffee-mug banana tomato-can water-bottle - item
    wood-table white-table black-table glass-table metal-table steel-table - table)
  (:init
    (on-table milk-carton wood-table)
    (on-table green-bottle white-table)
    (on-table red-apple black-table)
    (on-table cereal-box glass-table)
    (on-table coffee-mug metal-table)
    (on-table banana steel-table)
    (on-table tomato-can wood-table)
    (on-table water-bottle white-table)
    (robot-gripper-empty))
  (:goal
    (and
      (on-table milk-carton white-table)
      (on-table green-bottle black-table)
      (on-table red-apple glass-table)
      (on-table cereal-box metal-table)
      (on-table coffee-mug steel-table)
      (on-table banana wood-table)
      (on-table tomato-can white-table)
      (on-table water-bottle black-table)
      (robot-gripper-empty))))
