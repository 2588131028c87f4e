(define (problem rooms-3-2)
  (:domain rooms)
  (:objects study attic - room
            ann bob - agent
            lamp vase - item)
  (:init (door lobby study) (door study lobby) (door study attic) (door attic study)
         (in ann lobby) (in bob attic) (hands-free ann) (hands-free bob)
         (in lamp study) (in vase attic))
  (:goal (and (in lamp lobby) (in vase study))))
