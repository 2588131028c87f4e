; the PDDL order, with :requirements
(define (problem blocksworld-03)
  (:domain blocksworld)
  (:requirements :strips :typing)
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
