(define (problem schedule-2-1)
  (:domain schedule)
  (:objects a b - part
            red blue - colour)
  (:init (shape a oblong) (surface-condition a smooth) (temperature a cold)
         (shape b cylindrical) (surface-condition b rough) (painted b red) (temperature b cold)
         (has-paint spray-painter red) (has-paint spray-painter blue))
  (:goal (and (shape a cylindrical) (surface-condition b polished) (painted a blue))))
