(define (problem get-paid-3)
  (:domain briefcase)
  (:objects home office bank shop - location
            p d c - portable)
  (:init (at p home) (at d office) (at c bank) (in d) (is-at office))
  (:goal (and (at d home) (at p bank) (at c shop) (is-at home)
              (not (in p)) (not (in d)) (not (in c)))))
