(define (problem blocks-heavy-2) (:domain blocks-heavy)
  (:objects a b c d e - block)
  (:init (on a b) (ontable b) (on c d) (on d e) (ontable e) (clear a) (clear c) (handempty))
  (:goal (and (on e a) (on b c))))
