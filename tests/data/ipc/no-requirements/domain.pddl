;; No :requirements section at all, but typed (with a type hierarchy) and with constants.
(define (domain rooms)
  (:types room - object
          agent item - thing
          thing - object)
  (:constants lobby - room)
  (:predicates (in ?t - thing ?r - room)
               (door ?a ?b - room)
               (carrying ?a - agent ?i - item)
               (hands-free ?a - agent))

  (:action walk
    :parameters (?a - agent ?from ?to - room)
    :precondition (and (in ?a ?from) (door ?from ?to))
    :effect (and (not (in ?a ?from)) (in ?a ?to)))

  (:action grab
    :parameters (?a - agent ?i - item ?r - room)
    :precondition (and (in ?a ?r) (in ?i ?r) (hands-free ?a))
    :effect (and (not (in ?i ?r)) (carrying ?a ?i) (not (hands-free ?a))))

  (:action release
    :parameters (?a - agent ?i - item ?r - room)
    :precondition (and (in ?a ?r) (carrying ?a ?i))
    :effect (and (in ?i ?r) (not (carrying ?a ?i)) (hands-free ?a))))
