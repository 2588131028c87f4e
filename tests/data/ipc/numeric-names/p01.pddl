(define (problem counters-2-4)
  (:domain counters)
  (:objects 1st 2nd - counter
            0 1 2 3 - num
            00 01 10 11 - cell)
  (:init (succ 0 1) (succ 1 2) (succ 2 3)
         (adjacent 00 01) (adjacent 01 00) (adjacent 00 10) (adjacent 10 00)
         (adjacent 01 11) (adjacent 11 01) (adjacent 10 11) (adjacent 11 10)
         (value 1st 0) (value 2nd 3)
         (token-at 00))
  (:goal (and (value 1st 3) (value 2nd 1) (token-at 11) (bumped 1st 10))))
