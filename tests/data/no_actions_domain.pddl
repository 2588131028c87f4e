; A domain with predicates but no actions: nothing ever changes, so there are no fluent
; features and the only state is :init (issue 12).
(define (domain still-life)
  (:requirements :strips :typing)
  (:types item place)
  (:predicates
    (at ?i - item ?p - place)
    (fragile ?i - item)))
