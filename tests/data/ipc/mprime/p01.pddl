(define (problem strips-mprime-x-1)
  (:domain mystery-prime-strips)
  (:objects rice pepper chicken
            pleasure1 anger
            sciatica
            neptune jupiter
            surrey kentucky alsace)
  (:init (food rice) (food pepper) (food chicken)
         (eats rice pepper) (eats pepper rice) (eats pepper chicken) (eats chicken pepper)
         (pleasure pleasure1)
         (pain anger) (pain sciatica)
         (planet neptune) (planet jupiter) (orbits neptune jupiter)
         (province surrey) (province kentucky) (province alsace)
         (attacks surrey kentucky) (attacks kentucky alsace)
         (harmony pleasure1 jupiter)
         (craves pleasure1 rice)
         (craves anger rice) (craves sciatica pepper)
         (locale rice alsace) (locale pepper kentucky) (locale chicken surrey))
  (:goal (and (craves anger chicken) (craves sciatica rice))))
