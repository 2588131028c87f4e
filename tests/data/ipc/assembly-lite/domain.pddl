;; Assembly-lite: a cut-down IPC-1998 Assembly (ADL). Resources are committed one at a time
;; (universal precondition), parts go in under ordering constraints (forall/imply, or) and an
;; assembly becomes complete by a conditional effect with negated existential conditions.
(define (domain assembly)
  (:requirements :adl)
  (:types assembly resource)
  (:predicates (available ?x - assembly)
               (complete ?a - assembly)
               (requires ?a - assembly ?r - resource)
               (committed ?r - resource ?a - assembly)
               (incorporated ?part ?whole - assembly)
               (part-of ?part ?whole - assembly)
               (transient-part ?part ?whole - assembly)
               (assemble-order ?part1 ?part2 ?whole - assembly))

  (:action commit
    :parameters (?res - resource ?as - assembly)
    :precondition (forall (?other - assembly) (not (committed ?res ?other)))
    :effect (committed ?res ?as))

  (:action release
    :parameters (?res - resource ?as - assembly)
    :precondition (committed ?res ?as)
    :effect (not (committed ?res ?as)))

  (:action assemble
    :parameters (?part ?whole - assembly)
    :precondition (and (forall (?res - resource) (imply (requires ?whole ?res) (committed ?res ?whole)))
                       (or (part-of ?part ?whole) (transient-part ?part ?whole))
                       (available ?part)
                       (forall (?prev - assembly)
                         (imply (assemble-order ?prev ?part ?whole) (incorporated ?prev ?whole))))
    :effect (and (incorporated ?part ?whole)
                 (not (available ?part))
                 (when (and (not (exists (?p - assembly)
                                   (and (part-of ?p ?whole) (not (= ?p ?part))
                                        (not (incorporated ?p ?whole)))))
                            (not (exists (?tp - assembly)
                                   (and (transient-part ?tp ?whole) (not (= ?tp ?part))
                                        (incorporated ?tp ?whole))))
                            (not (transient-part ?part ?whole)))
                       (and (complete ?whole) (available ?whole)))))

  (:action remove
    :parameters (?part ?whole - assembly)
    :precondition (and (forall (?res - resource) (imply (requires ?whole ?res) (committed ?res ?whole)))
                       (incorporated ?part ?whole)
                       (transient-part ?part ?whole))
    :effect (and (not (incorporated ?part ?whole))
                 (available ?part)
                 (when (not (exists (?p - assembly)
                              (and (part-of ?p ?whole) (not (incorporated ?p ?whole)))))
                       (and (complete ?whole) (available ?whole))))))
