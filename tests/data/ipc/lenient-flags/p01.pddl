(define (problem courier-3-2-1)
  (:domain courier)
  (:objects depot north south - location
            box1 box2 - parcel
            van1 - van)
  (:init (road depot north) (road north depot) (road depot south) (road south depot)
         (at-van van1 depot)
         (at box1 depot) (at box2 north))
  (:goal (and (delivered box1) (at box1 south) (delivered box2) (at box2 depot))))
