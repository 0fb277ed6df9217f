add_subdirectory(app)
add_subdirectory(actor)
add_subdirectory(learner)
