;; two suits of two cards, one free cell, two columns
(define (problem freecell-2-2-1-2)
  (:domain freecell)
  (:objects s0 sa s2 h0 ha h2 - card
            spade heart - suitsort
            n0 n1 n2 - num)
  (:init (value s0 n0) (value h0 n0)
         (value sa n1) (value ha n1)
         (value s2 n2) (value h2 n2)
         (suit s0 spade) (suit sa spade) (suit s2 spade)
         (suit h0 heart) (suit ha heart) (suit h2 heart)
         (successor n1 n0) (successor n2 n1)
         (canstack sa h2) (canstack ha s2)
         (home s0) (home h0)
         (cellspace n1)
         (colspace n0)
         (clear ha) (on ha s2) (bottomcol s2)
         (clear h2) (on h2 sa) (bottomcol sa))
  (:goal (and (home s2) (home h2))))
