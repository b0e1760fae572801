#pragma once
// The one place that includes OpenGL. glvnd's libGL exports every core entry point up to 4.6, so
// with prototypes enabled the client calls OpenGL 3.3 core directly, without a function loader.
// GLFW is told not to include any GL header of its own.

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
