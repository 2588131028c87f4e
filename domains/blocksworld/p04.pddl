(define (problem blocksworld-04)
  (:domain blocksworld)
  (:objects
    a b c d - block)
  (:init
    (ontable a)
    (ontable b)
    (ontable c)
    (ontable d)
    (clear a)
    (clear b)
    (clear c)
    (clear d)
    (handempty))
  (:goal
    (and
      (on a b)
      (on b c)
      (on c d)
      (ontable d))))
