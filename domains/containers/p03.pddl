(define (problem containers-03)
  (:domain containers)
  (:objects
    box1 box2 box3 - box)
  (:init
    (loose box1)
    (loose box2)
    (loose box3)
    (empty box1)
    (empty box2)
    (empty box3))
  (:goal
    (and
      (in box1 box2)
      (in box2 box3)
      (loose box3))))
