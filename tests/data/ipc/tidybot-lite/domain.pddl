;; Tidybot-lite: a cut-down IPC-2011 Tidybot. One-armed robots on a floor graph tidy items
;; between surfaces, optionally using a cart (pushing it needs the gripper).
(define (domain tidybot-lite)
  (:requirements :strips :typing)
  (:types robot cart item location)
  (:predicates (base-at ?r - robot ?l - location)
               (base-free ?l - location)
               (floor ?l - location)
               (adjacent ?l1 ?l2 - location)
               (reach ?l ?s - location)
               (item-on ?i - item ?s - location)
               (gripper-empty ?r - robot)
               (holding ?r - robot ?i - item)
               (cart-at ?c - cart ?l - location)
               (on-cart ?i - item ?c - cart)
               (pushing ?r - robot ?c - cart)
               (not-pushing ?r - robot)
               (goal-surface ?i - item ?s - location)
               (done ?i - item))

  (:action move
    :parameters (?r - robot ?from ?to - location)
    :precondition (and (base-at ?r ?from) (adjacent ?from ?to) (floor ?to) (base-free ?to) (not-pushing ?r))
    :effect (and (not (base-at ?r ?from)) (base-free ?from) (base-at ?r ?to) (not (base-free ?to))))

  (:action push-cart
    :parameters (?r - robot ?c - cart ?from ?to - location)
    :precondition (and (base-at ?r ?from) (adjacent ?from ?to) (floor ?to) (base-free ?to)
                       (pushing ?r ?c) (cart-at ?c ?from))
    :effect (and (not (base-at ?r ?from)) (base-free ?from) (base-at ?r ?to) (not (base-free ?to))
                 (not (cart-at ?c ?from)) (cart-at ?c ?to)))

  (:action grasp-cart
    :parameters (?r - robot ?c - cart ?l - location)
    :precondition (and (base-at ?r ?l) (cart-at ?c ?l) (not-pushing ?r) (gripper-empty ?r))
    :effect (and (pushing ?r ?c) (not (not-pushing ?r)) (not (gripper-empty ?r))))

  (:action release-cart
    :parameters (?r - robot ?c - cart)
    :precondition (pushing ?r ?c)
    :effect (and (not (pushing ?r ?c)) (not-pushing ?r) (gripper-empty ?r)))

  (:action pick
    :parameters (?r - robot ?i - item ?l ?s - location)
    :precondition (and (base-at ?r ?l) (reach ?l ?s) (item-on ?i ?s) (gripper-empty ?r))
    :effect (and (holding ?r ?i) (not (item-on ?i ?s)) (not (gripper-empty ?r))))

  (:action place
    :parameters (?r - robot ?i - item ?l ?s - location)
    :precondition (and (base-at ?r ?l) (reach ?l ?s) (holding ?r ?i))
    :effect (and (item-on ?i ?s) (gripper-empty ?r) (not (holding ?r ?i))))

  (:action put-on-cart
    :parameters (?r - robot ?i - item ?c - cart ?l - location)
    :precondition (and (base-at ?r ?l) (cart-at ?c ?l) (holding ?r ?i))
    :effect (and (on-cart ?i ?c) (gripper-empty ?r) (not (holding ?r ?i))))

  (:action take-from-cart
    :parameters (?r - robot ?i - item ?c - cart ?l - location)
    :precondition (and (base-at ?r ?l) (cart-at ?c ?l) (on-cart ?i ?c) (gripper-empty ?r))
    :effect (and (holding ?r ?i) (not (on-cart ?i ?c)) (not (gripper-empty ?r))))

  (:action finish-object
    :parameters (?r - robot ?i - item ?l ?s - location)
    :precondition (and (base-at ?r ?l) (reach ?l ?s) (holding ?r ?i) (goal-surface ?i ?s))
    :effect (and (done ?i) (gripper-empty ?r) (not (holding ?r ?i)))))
