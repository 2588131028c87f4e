(define (problem still-life-p01)
  (:domain still-life)
  (:objects
    vase cup - item
    shelf table - place)
  (:init
    (at vase shelf)
    (at cup table)
    (fragile vase))
  (:goal (and (at vase shelf))))
