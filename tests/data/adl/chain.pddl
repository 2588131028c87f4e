; conditional adds of binary relations: `link` stays acyclic (the induction proof must see the
; conditional add), `pull` may add several edges at once and gets cycles
(define (domain chain)
  (:requirements :adl)
  (:types node)
  (:predicates (link ?x ?y - node) (pull ?x ?y - node) (glued ?x - node) (magnet ?x - node))
  (:action attach
    :parameters (?x ?y - node)
    :precondition (and (not (= ?x ?y))
                       (not (exists (?z - node) (link ?z ?x)))
                       (not (exists (?w - node) (link ?y ?w))))
    :effect (when (not (glued ?x)) (link ?x ?y)))
  (:action detach
    :parameters (?x ?y - node)
    :precondition (link ?x ?y)
    :effect (not (link ?x ?y)))
  (:action glue
    :parameters (?x - node)
    :precondition (and (magnet ?x) (not (glued ?x)))
    :effect (glued ?x))
  (:action attract
    :parameters (?x - node)
    :precondition ()
    :effect (forall (?y - node) (when (and (magnet ?y) (not (= ?x ?y))) (pull ?x ?y)))))
