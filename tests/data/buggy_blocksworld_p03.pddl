(define (problem buggy-blocksworld-03)
  (:domain buggy-blocksworld)
  (:objects
    a b c - block)
  (:init
    (ontable a)
    (ontable b)
    (ontable c)
    (clear a)
    (clear b)
    (clear c)
    (handempty))
  (:goal
    (and
      (on a b)
      (on b c)
      (ontable c))))
