(define (problem lights-3-2)
  (:domain lights)
  (:objects hall kitchen cellar - room
            r1 r2 - robot)
  (:init (adj hall kitchen) (adj kitchen hall) (adj hall cellar) (adj cellar hall)
         (locked cellar)
         (at r1 hall) (at r2 kitchen) (has-key r2))
  (:goal (and (lit cellar) (lit kitchen) (not (lit hall)))))
