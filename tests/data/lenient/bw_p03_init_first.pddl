; :init before :objects
(define (problem blocksworld-03)
  (:domain blocksworld)
  (:init
    (ontable a)
    (ontable b)
    (ontable c)
    (clear a)
    (clear b)
    (clear c)
    (handempty))
  (:objects
    a b c - block)
  (:goal
    (and
      (on a b)
      (on b c)
      (ontable c))))
