/* Size of a model's error message buffer (a message names the model and the parameter). */
#ifndef MESSAGE_H
#define MESSAGE_H
#define MESSAGE_MAX 1024
#endif
