(define (problem parking-c4-k3)
  (:domain parking)
  (:objects car_0 car_1 car_2 car_3 - car
            curb_0 curb_1 curb_2 - curb)
  (:init (at-curb car_0) (at-curb-num car_0 curb_0) (behind-car car_3 car_0) (car-clear car_3)
         (at-curb car_1) (at-curb-num car_1 curb_1) (behind-car car_2 car_1) (car-clear car_2)
         (curb-clear curb_2))
  (:goal (and (at-curb-num car_3 curb_1) (behind-car car_1 car_0) (at-curb-num car_2 curb_2))))
