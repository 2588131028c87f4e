;; Miconic-10 (IPC-2000, ADL track, simplified): stopping boards and serves passengers by
;; conditional effects; the stop precondition uses forall/imply, or and exists (VIP first,
;; no-access floors).
(define (domain miconic)
  (:requirements :adl :typing)
  (:types passenger - object
          floor - object)
  (:predicates (origin ?person - passenger ?floor - floor)
               (destin ?person - passenger ?floor - floor)
               (above ?floor1 - floor ?floor2 - floor)
               (boarded ?person - passenger)
               (served ?person - passenger)
               (lift-at ?floor - floor)
               (vip ?person - passenger)
               (no-access ?person - passenger ?floor - floor))

  (:action stop
    :parameters (?f - floor)
    :precondition (and (lift-at ?f)
                       ;; no boarded passenger is barred from this floor
                       (forall (?p - passenger) (imply (boarded ?p) (not (no-access ?p ?f))))
                       ;; while a VIP is unserved, only stop for a VIP
                       (imply (exists (?v - passenger) (and (vip ?v) (not (served ?v))))
                              (exists (?v - passenger)
                                (and (vip ?v)
                                     (or (and (boarded ?v) (destin ?v ?f))
                                         (and (origin ?v ?f) (not (boarded ?v)) (not (served ?v)))))))
                       ;; the stop must be useful
                       (or (exists (?p - passenger) (and (boarded ?p) (destin ?p ?f)))
                           (exists (?p - passenger) (and (origin ?p ?f) (not (boarded ?p)) (not (served ?p))))))
    :effect (and (forall (?p - passenger)
                   (when (and (boarded ?p) (destin ?p ?f))
                     (and (not (boarded ?p)) (served ?p))))
                 (forall (?p - passenger)
                   (when (and (origin ?p ?f) (not (boarded ?p)) (not (served ?p))
                              (not (no-access ?p ?f)))
                     (boarded ?p)))))

  (:action up
    :parameters (?f1 - floor ?f2 - floor)
    :precondition (and (lift-at ?f1) (above ?f1 ?f2))
    :effect (and (lift-at ?f2) (not (lift-at ?f1))))

  (:action down
    :parameters (?f1 - floor ?f2 - floor)
    :precondition (and (lift-at ?f1) (above ?f2 ?f1))
    :effect (and (lift-at ?f2) (not (lift-at ?f1)))))
