;; Schedule-lite: a cut-down IPC-2000 Schedule (ADL). Machines are constants; one time step
;; frees every machine and part (unconditional forall); operations reset a part's other
;; attributes by quantified conditional effects.
(define (domain schedule)
  (:requirements :adl :typing)
  (:types part machine ashape colour surface temperature)
  (:constants cylindrical oblong - ashape
              polisher roller lathe spray-painter - machine
              polished rough smooth - surface
              cold hot - temperature)
  (:predicates (shape ?obj - part ?s - ashape)
               (surface-condition ?obj - part ?sc - surface)
               (painted ?obj - part ?c - colour)
               (has-paint ?m - machine ?c - colour)
               (temperature ?obj - part ?t - temperature)
               (busy ?m - machine)
               (scheduled ?obj - part))

  (:action do-polish
    :parameters (?x - part)
    :precondition (and (not (busy polisher)) (not (scheduled ?x)) (temperature ?x cold))
    :effect (and (busy polisher) (scheduled ?x) (surface-condition ?x polished)
                 (forall (?oldsurface - surface)
                   (when (and (surface-condition ?x ?oldsurface) (not (= ?oldsurface polished)))
                     (not (surface-condition ?x ?oldsurface))))))

  (:action do-roll
    :parameters (?x - part)
    :precondition (and (not (busy roller)) (not (scheduled ?x)))
    :effect (and (busy roller) (scheduled ?x) (shape ?x cylindrical) (temperature ?x hot)
                 (when (temperature ?x cold) (not (temperature ?x cold)))
                 (forall (?oldshape - ashape)
                   (when (and (shape ?x ?oldshape) (not (= ?oldshape cylindrical)))
                     (not (shape ?x ?oldshape))))
                 (forall (?oldpaint - colour)
                   (when (painted ?x ?oldpaint) (not (painted ?x ?oldpaint))))
                 (forall (?oldsurface - surface)
                   (when (surface-condition ?x ?oldsurface) (not (surface-condition ?x ?oldsurface))))))

  (:action do-lathe
    :parameters (?x - part)
    :precondition (and (not (busy lathe)) (not (scheduled ?x)))
    :effect (and (busy lathe) (scheduled ?x) (surface-condition ?x rough) (shape ?x cylindrical)
                 (forall (?oldshape - ashape)
                   (when (and (shape ?x ?oldshape) (not (= ?oldshape cylindrical)))
                     (not (shape ?x ?oldshape))))
                 (forall (?oldsurface - surface)
                   (when (and (surface-condition ?x ?oldsurface) (not (= ?oldsurface rough)))
                     (not (surface-condition ?x ?oldsurface))))
                 (forall (?oldpaint - colour)
                   (when (painted ?x ?oldpaint) (not (painted ?x ?oldpaint))))))

  (:action do-spray-paint
    :parameters (?x - part ?newpaint - colour)
    :precondition (and (has-paint spray-painter ?newpaint) (not (busy spray-painter))
                       (not (scheduled ?x)) (temperature ?x cold))
    :effect (and (busy spray-painter) (scheduled ?x) (painted ?x ?newpaint)
                 (forall (?oldpaint - colour)
                   (when (not (= ?oldpaint ?newpaint)) (not (painted ?x ?oldpaint))))))

  (:action do-time-step
    :parameters ()
    :effect (and (forall (?x - part) (not (scheduled ?x)))
                 (forall (?m - machine) (not (busy ?m))))))
