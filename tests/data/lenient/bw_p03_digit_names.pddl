; objects whose names start with a digit (Fast Downward accepts them, unified-planning does not)
(define (problem blocksworld-03)
  (:domain blocksworld)
  (:objects
    1a 2 10 - block)
  (:init
    (ontable 1a)
    (ontable 2)
    (ontable 10)
    (clear 1a)
    (clear 2)
    (clear 10)
    (handempty))
  (:goal
    (and
      (on 1a 2)
      (on 2 10)
      (ontable 10))))
