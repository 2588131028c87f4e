(define (problem tidybot-lite-1-1-2)
  (:domain tidybot-lite)
  (:objects robot1 - robot
            cart1 - cart
            book cup - item
            x1 x2 x3 x4 table desk - location)
  (:init (floor x1) (floor x2) (floor x3) (floor x4)
         (adjacent x1 x2) (adjacent x2 x1) (adjacent x2 x3) (adjacent x3 x2)
         (adjacent x3 x4) (adjacent x4 x3)
         (reach x1 table) (reach x4 desk)
         (base-at robot1 x2) (base-free x1) (base-free x3) (base-free x4)
         (gripper-empty robot1) (not-pushing robot1)
         (cart-at cart1 x3)
         (item-on book table) (item-on cup desk)
         (goal-surface book desk) (goal-surface cup table))
  (:goal (and (done book) (done cup))))
