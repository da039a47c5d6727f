;; One parcel from the depot of city c1 to the depot of city c2.
(define (problem deliver-p1)
  (:domain logistics)
  (:objects c1 c2 - city
            c1-depot c2-depot - location
            c1-port c2-port - airport
            t1 t2 t3 - truck
            plane - airplane
            p1 - package)
  (:init (in-city c1-depot c1) (in-city c1-port c1)
         (in-city c2-depot c2) (in-city c2-port c2)
         (at t1 c1-depot) (at t2 c1-depot) (at t3 c2-port)
         (at plane c1-port)
         (at p1 c1-depot))
  (:goal (at p1 c2-depot)))
