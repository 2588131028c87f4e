(define (problem containers-04)
  (:domain containers)
  (:objects
    box1 box2 box3 box4 - box)
  (:init
    (loose box1)
    (loose box2)
    (loose box3)
    (loose box4)
    (empty box1)
    (empty box2)
    (empty box3)
    (empty box4))
  (:goal
    (and
      (in box1 box2)
      (in box2 box3)
      (in box3 box4)
      (loose box4))))
