(define (problem blocksworld-02)
  (:domain blocksworld)
  (:objects
    a b - block)
  (:init
    (ontable a)
    (ontable b)
    (clear a)
    (clear b)
    (handempty))
  (:goal
    (and
      (on a b)
      (ontable b))))
