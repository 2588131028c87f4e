(define (problem containers-05)
  (:domain containers)
  (:objects
    box1 box2 box3 box4 box5 - box)
  (:init
    (loose box1)
    (loose box2)
    (loose box3)
    (loose box4)
    (loose box5)
    (empty box1)
    (empty box2)
    (empty box3)
    (empty box4)
    (empty box5))
  (:goal
    (and
      (in box1 box2)
      (in box2 box3)
      (in box3 box4)
      (in box4 box5)
      (loose box5))))
