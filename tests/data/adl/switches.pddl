; effect conditions on a static atom: a switch lights exactly the lamps wired to it
(define (domain switches)
  (:requirements :adl)
  (:types switch lamp)
  (:predicates (wired ?s - switch ?l - lamp) (on ?l - lamp) (pressed ?s - switch) (broken ?l - lamp))
  (:action press
    :parameters (?s - switch)
    :precondition (not (pressed ?s))
    :effect (and (pressed ?s)
                 (forall (?l - lamp) (when (and (wired ?s ?l) (not (broken ?l))) (on ?l)))))
  (:action release
    :parameters (?s - switch)
    :precondition (pressed ?s)
    :effect (and (not (pressed ?s)) (forall (?l - lamp) (when (wired ?s ?l) (not (on ?l))))))
  (:action smash
    :parameters (?l - lamp)
    :precondition (on ?l)
    :effect (and (broken ?l) (not (on ?l)))))
