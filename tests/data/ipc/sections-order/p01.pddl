; the problem repeats (:requirements) (allowed, rarely seen) and names no :objects of the
; domain's constant again
(define (problem shuffle-3)
  (:domain shuffle)
  (:requirements :typing)
  (:objects c1 c2 c3 - cell
            t1 t2 - token)
  (:init (next home c1) (next c1 c2) (next c2 c3) (next c3 c1)
         (at t1 home) (at t2 c2)
         (free c1) (free c3))
  (:goal (and (marked c3) (marked c1) (at t1 c2))))
