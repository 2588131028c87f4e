(define (problem strips-sat-x-1)
  (:domain satellite)
  (:objects satellite0 - satellite
            instrument0 instrument1 - instrument
            image1 spectrograph2 - mode
            star0 phenomenon1 planet2 - direction)
  (:init (supports instrument0 image1)
         (calibration_target instrument0 star0)
         (supports instrument1 spectrograph2)
         (calibration_target instrument1 star0)
         (on_board instrument0 satellite0)
         (on_board instrument1 satellite0)
         (power_avail satellite0)
         (pointing satellite0 phenomenon1))
  (:goal (and (have_image phenomenon1 image1) (have_image planet2 spectrograph2))))
