; :requirements after :objects, :domain last
(define (problem blocksworld-03)
  (:objects
    a b c - block)
  (:requirements :strips :typing)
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
      (ontable c)))
  (:domain blocksworld))
